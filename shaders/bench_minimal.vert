#version 330 core
// The benchmark's lower bounds: the Phong frame's two varyings, without phongview's shader.
uniform mat4 u_clip_from_world;
in vec3 a_position;
in vec3 a_normal;
out vec3 v_position;
out vec3 v_normal;
void main() {
    gl_Position = u_clip_from_world * vec4(a_position, 1.0);
    v_position = a_position;
    v_normal = a_normal;
}
