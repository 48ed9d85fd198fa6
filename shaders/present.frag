#version 330 core
// A window's 3D frame drawn into its viewport: texel for pixel at full size (the bytes the
// renderer wrote, unchanged), filtered up from a reduced frame while the camera moves.
// DECODES: the image is stored as sRGB8, which sampling decodes: encoded again here, to
// the bytes the shader wrote.
#ifndef DECODES
#define DECODES 0
#endif

#include "color.glsl"

uniform sampler2D u_frame;
uniform vec2 u_viewport_origin;  // the viewport's lower-left corner, in window pixels
uniform vec2 u_viewport_size;
out vec4 f_color;

void main() {
    vec2 uv = (gl_FragCoord.xy - u_viewport_origin) / u_viewport_size;
    vec3 rgb = texture(u_frame, uv).rgb;
#if DECODES
    rgb = linear_to_srgb(rgb);
#endif
    f_color = vec4(rgb, 1.0);
}
