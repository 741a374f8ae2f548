#version 450 core
// Static meshes, the ground and the water: world-space position and normal, and the sun's view of it.
layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
uniform mat4 uViewProjection;
uniform mat4 uView;
uniform mat4 uLightViewProjection;
out vec3 vWorld;
out vec3 vNormal;
out vec4 vLight;
out vec3 vEyePosition;
void main() {
  vWorld = inPosition;
  vNormal = inNormal;
  vLight = uLightViewProjection * vec4(inPosition, 1.0);
  vEyePosition = (uView * vec4(inPosition, 1.0)).xyz;
  gl_Position = uViewProjection * vec4(inPosition, 1.0);
}
