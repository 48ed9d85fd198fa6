#version 330 core
// A line set, unlit: k_d times the vertex colours, clamped and encoded as phong.frag does.
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#include "color.glsl"
uniform vec3 u_diffuse;
in vec3 v_color;
out vec4 f_color;
void main() {
    vec3 color = clamp(u_diffuse * v_color, 0.0, 1.0);
#if OUTPUT_SRGB
    color = linear_to_srgb(color);
#endif
    f_color = vec4(color, 1.0);
}
