#version 330 core
// A window's overlay (the probe's vectors): positions already in clip space, projected on the
// CPU in float64 with the frame's own clip_from_world, so they sit on the drawn surface.
in vec4 a_clip;
void main() { gl_Position = a_clip; }
