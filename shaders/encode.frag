#version 330 core
// Encodes the resolved linear image (MSAA path): clamp, then sRGB or linear, to 8 bits.
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#include "color.glsl"
uniform sampler2D u_linear;
in vec2 v_uv;
out vec4 f_color;
void main() {
    vec3 color = clamp(texelFetch(u_linear, ivec2(gl_FragCoord.xy), 0).rgb, 0.0, 1.0);
#if OUTPUT_SRGB
    color = linear_to_srgb(color);
#endif
    f_color = vec4(color, 1.0);
}
