#version 330 core
// The benchmark's cheapest lit program: the ambient and diffuse terms of one directional
// light, two-sided, clamped and written linear. No specular, no sRGB encoding: what any
// per-fragment lighting pays for its normal's normalisation and one dot product.
uniform vec3 u_to_light;      // L
uniform vec3 u_ambient_term;  // k_a i_a
uniform vec3 u_diffuse_term;  // k_d i_d
in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;
void main() {
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    vec3 color = u_ambient_term + u_diffuse_term * max(dot(N, u_to_light), 0.0);
    f_color = vec4(clamp(color, 0.0, 1.0), 1.0);
}
