#version 330 core
// The benchmark's minimal per-fragment Phong: one directional light, two-sided, clamped and
// sRGB-encoded as phongview's program is, written as plainly as it can be.
#include "color.glsl"
uniform vec3 u_eye;
uniform vec3 u_to_light;      // L
uniform vec3 u_ambient_term;  // k_a i_a
uniform vec3 u_diffuse_term;  // k_d i_d
uniform vec3 u_specular_term; // k_s i_s
uniform float u_shininess;
in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;
void main() {
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    vec3 V = normalize(u_eye - v_position);
    float n_dot_l = dot(N, u_to_light);
    vec3 color = u_ambient_term;
    if (n_dot_l > 0.0) {
        float r_dot_v = max(dot(2.0 * n_dot_l * N - u_to_light, V), 0.0);
        color += u_diffuse_term * n_dot_l + u_specular_term * pow(r_dot_v, u_shininess);
    }
    f_color = vec4(linear_to_srgb(clamp(color, 0.0, 1.0)), 1.0);
}
