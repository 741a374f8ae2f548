#version 450 core
// Legend quads in pixels (origin top-left of the view).
layout(location = 0) in vec2 inPixel;
layout(location = 1) in vec2 inUv;
uniform vec2 uViewportSize;
out vec2 vUv;
void main() {
  vUv = inUv;
  gl_Position = vec4(inPixel.x / uViewportSize.x * 2.0 - 1.0, 1.0 - inPixel.y / uViewportSize.y * 2.0, 0.0, 1.0);
}
