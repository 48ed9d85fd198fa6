#version 330 core
// The flat-colour floor plus what per-fragment shading cannot avoid: the position and the
// normal interpolated and read (used, so that the compiler keeps them).
uniform vec3 u_color;
in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;
void main() { f_color = vec4(u_color + 1e-3 * (v_position + v_normal), 1.0); }
