#version 330 core
// Transparency's full-screen passes (gl.transparency), on linear float images:
//   STEP 0: a peeled layer, blended under what is accumulated (the GL's blending does
//           dst + (1 - dst.a) src);
//   STEP 1: the accumulated layers over the opaque layer: accum + (1 - accum.a) opaque;
//   STEP 2: weighted blended: accum.rgb / accum.a over the opaque layer, by the revealage.
// STEP 1 and 2 average SCALE x SCALE texels of the images a pixel (the supersampling that
// stands in for MSAA), then clamp and encode as the Phong program does; STRAIGHT_ALPHA
// writes the colour of what covers the pixel and the coverage in alpha.
#ifndef STEP
#define STEP 1
#endif
#ifndef SCALE
#define SCALE 1
#endif
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#ifndef STRAIGHT_ALPHA
#define STRAIGHT_ALPHA 0
#endif
#include "color.glsl"
uniform sampler2D u_layer;    // STEP 0: the layer; else the accumulated layers (or sum)
uniform sampler2D u_opaque;   // rgb linear colour, a coverage (0 on a transparent background)
uniform sampler2D u_reveal;   // STEP 2: the product of (1 - a)
out vec4 f_color;

vec4 over_opaque(ivec2 texel) {
    vec4 front = texelFetch(u_layer, texel, 0);
    vec4 back = texelFetch(u_opaque, texel, 0);
    back.rgb = clamp(back.rgb, 0.0, 1.0) * back.a;  // premultiplied by its coverage
#if STEP == 2
    float reveal = texelFetch(u_reveal, texel, 0).r;
    vec3 mean = front.a > 1e-8 ? front.rgb / front.a : vec3(0.0);
    return vec4(mean * (1.0 - reveal), 1.0 - reveal) + back * reveal;
#else
    return front + (1.0 - front.a) * back;
#endif
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
#if STEP == 0
    f_color = texelFetch(u_layer, pixel, 0);
#else
    vec4 sum = vec4(0.0);
    for (int y = 0; y < SCALE; ++y)
        for (int x = 0; x < SCALE; ++x)
            sum += over_opaque(pixel * SCALE + ivec2(x, y));
    vec4 c = sum / float(SCALE * SCALE);  // premultiplied: coverage-weighted colour
#if STRAIGHT_ALPHA
    vec3 color = c.a > 0.0 ? clamp(c.rgb / c.a, 0.0, 1.0) : vec3(0.0);
    float alpha = c.a;
#else
    vec3 color = clamp(c.rgb, 0.0, 1.0);
    float alpha = 1.0;
#endif
#if OUTPUT_SRGB
    color = linear_to_srgb(color);
#endif
    f_color = vec4(color, alpha);
#endif
}
