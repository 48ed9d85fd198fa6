#version 330 core
// The ground grid (model/aids.py): lines at whole cells, a pixel wide (their coverage from
// the cell position's screen-space derivative), faded with the distance from the model's
// centre and where lines crowd closer than a couple of pixels. Mixed over the background in
// linear light and written opaque: it is drawn first, and the model is drawn over it.
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#ifndef STRAIGHT_ALPHA
#define STRAIGHT_ALPHA 0
#endif
#include "color.glsl"
uniform vec3 u_background;   // linear
uniform vec3 u_line_color;   // linear
uniform vec2 u_centre_cell;  // the model's centre, in cells
uniform float u_reach_cells; // where the grid has faded out
in vec2 v_cell;
out vec4 f_color;

void main() {
    vec2 width = fwidth(v_cell);
    vec2 to_line = abs(fract(v_cell - 0.5) - 0.5) / max(width, vec2(1e-6));
    float line = 1.0 - min(min(to_line.x, to_line.y), 1.0);
    float fade = 1.0 - smoothstep(0.35, 1.0, length(v_cell - u_centre_cell) / u_reach_cells);
    float crowd = 1.0 - smoothstep(0.25, 0.5, max(width.x, width.y));
    float a = line * fade * crowd;
    if (a <= 0.0) discard;
#if STRAIGHT_ALPHA
    vec3 color = u_line_color;  // over a transparent background: coverage in alpha
#else
    vec3 color = mix(u_background, u_line_color, a);
    a = 1.0;
#endif
#if OUTPUT_SRGB
    color = linear_to_srgb(color);
#endif
    f_color = vec4(color, a);
}
