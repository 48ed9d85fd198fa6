#version 330 core
// The benchmark's floor: rasterise and write one colour, no shading.
uniform mat4 u_clip_from_world;
in vec3 a_position;
void main() { gl_Position = u_clip_from_world * vec4(a_position, 1.0); }
