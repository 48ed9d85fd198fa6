#version 330 core
// The ground grid's quad, in the renderer's recentred space; a_cell is the in-plane position
// in grid cells (world units / spacing).
uniform mat4 u_clip_from_world;
in vec3 a_position;
in vec2 a_cell;
out vec2 v_cell;
void main() {
    gl_Position = u_clip_from_world * vec4(a_position, 1.0);
    v_cell = a_cell;
}
