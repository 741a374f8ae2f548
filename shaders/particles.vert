#version 450 core
// Particles as point sprites of a world-space diameter.
layout(location = 0) in vec3 inPosition;
layout(location = 1) in float inValue;
uniform mat4 uViewProjection;
uniform mat4 uView;
uniform mat4 uProjection;
uniform float uDiameter;
uniform float uViewportHeight;
out float vValue;
void main() {
  vec4 eye = uView * vec4(inPosition, 1.0);
  gl_Position = uViewProjection * vec4(inPosition, 1.0);
  gl_PointSize = max(1.0, uDiameter * uProjection[1][1] * 0.5 * uViewportHeight / max(-eye.z, 1e-4));
  vValue = inValue;
}
