#version 330 core
// A line set's segments as screen-space quads u_line_width pixels wide (GL's wide lines are
// not in every core context): each segment is 6 vertices, a_corner.x picking its end
// (0 start, 1 end) and a_corner.y its side (-1, +1). Ends behind the camera are left out.
#ifndef CLIP_PLANE
#define CLIP_PLANE 0
#endif
uniform mat4 u_clip_from_world;
#if CLIP_PLANE
uniform vec4 u_clip_plane;  // as phong.vert's: the cut-away side of the section is clipped
#endif
uniform vec2 u_target_size;
uniform float u_line_width;
in vec3 a_start;
in vec3 a_end;
in vec2 a_corner;
in vec3 a_color;
out vec3 v_color;

void main() {
    vec4 a = u_clip_from_world * vec4(a_start, 1.0);
    vec4 b = u_clip_from_world * vec4(a_end, 1.0);
    v_color = a_color;
    if (a.w <= 0.0 || b.w <= 0.0) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the view: dropped
#if CLIP_PLANE
        gl_ClipDistance[0] = -1.0;
#endif
        return;
    }
    vec2 sa = a.xy / a.w * u_target_size, sb = b.xy / b.w * u_target_size;
    vec2 along = sb - sa;
    vec2 dir = dot(along, along) > 0.0 ? normalize(along) : vec2(1.0, 0.0);
    vec2 across = vec2(-dir.y, dir.x);
    vec4 p = a_corner.x < 0.5 ? a : b;
#if CLIP_PLANE
    gl_ClipDistance[0] = dot(u_clip_plane, vec4(a_corner.x < 0.5 ? a_start : a_end, 1.0));
#endif
    p.xy += across * (a_corner.y * u_line_width) / u_target_size * p.w;
    gl_Position = p;
}
