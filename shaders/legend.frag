#version 450 core
#include "common.glsl"
// mode 0: the colour bar (uv.y = 1 at the top = maximum); 1: a glyph from the font; 2: a solid panel.
in vec2 vUv;
uniform int uMode;
uniform int uCategorical;
uniform sampler2D uFont;
out vec4 outColour;
void main() {
  if (uMode == 0) {
    outColour = vec4(uCategorical != 0 ? typeColour(floor(vUv.y * 2.999)) : colourMap(vUv.y), 1.0);
  } else if (uMode == 1) {
    if (texture(uFont, vUv).r < 0.5) discard;
    outColour = vec4(vec3(1.0), 1.0);
  } else {
    outColour = vec4(vec3(0.02), 1.0);
  }
}
