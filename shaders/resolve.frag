#version 330 core
// MSAA resolve: the mean of a pixel's samples. With OUTPUT_SRGB the samples are sRGB8, which
// texelFetch decodes, so the mean is taken in linear light and encoded again here; the output
// is written as it is (GL_FRAMEBUFFER_SRGB off), exactly like the shader's own pixels.
#ifndef SAMPLES
#define SAMPLES 4
#endif
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#ifndef STRAIGHT_ALPHA
#define STRAIGHT_ALPHA 0
#endif

#include "color.glsl"

uniform sampler2DMS u_samples;
out vec4 f_color;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 sum = vec4(0.0);
    for (int i = 0; i < SAMPLES; ++i)
        sum += texelFetch(u_samples, pixel, i);
    vec4 mean = sum / float(SAMPLES);
#if STRAIGHT_ALPHA
    // A transparent background (alpha 0) adds nothing: the colour of the covered samples.
    if (mean.a > 0.0) mean.rgb /= mean.a;
#endif
#if OUTPUT_SRGB
    mean.rgb = linear_to_srgb(mean.rgb);
#endif
    f_color = mean;
}
