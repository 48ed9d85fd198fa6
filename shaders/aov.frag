#version 330 core
// rgb: the world-space unit normal the shading uses (flipped towards the viewer on back faces
// when TWO_SIDED); a: the camera-space depth. Written to a float32 target cleared to
// (0, 0, 0, +inf).
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
in vec3 v_normal;
in float v_depth;
out vec4 f_aov;

void main() {
    vec3 N = normalize(v_normal);
#if TWO_SIDED
    if (!gl_FrontFacing) N = -N;
#endif
    f_aov = vec4(N, v_depth);
}
