#version 450 core
#include "common.glsl"
in float vValue;
uniform float uMinimum;
uniform float uMaximum;
uniform int uCategorical;
out vec4 outColour;
void main() {
  vec2 p = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(p, p);
  if (r2 > 1.0) discard;
  vec3 albedo = uCategorical != 0 ? typeColour(vValue) : colourMap((vValue - uMinimum) / max(uMaximum - uMinimum, 1e-20));
  float shade = 0.55 + 0.45 * sqrt(1.0 - r2);  // a sphere lit from the viewer
  outColour = vec4(albedo * shade, 1.0);
}
