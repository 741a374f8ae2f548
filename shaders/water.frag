#version 450 core
#include "common.glsl"
#include "shadow.glsl"
// Water: Schlick Fresnel (n = 1.33) between the reflected sky and the refracted opaque pass, Beer-Lambert
// absorption over the distance travelled in the water (front face to the nearer of the water's back face
// and the opaque scene behind), and the sun's highlight.
in vec3 vWorld;
in vec3 vNormal;
in vec4 vLight;
in vec3 vEyePosition;
uniform vec3 uEye;
uniform mat4 uView;
uniform mat4 uProjection;
uniform vec2 uViewportSize;
uniform sampler2D uSceneColour;
uniform sampler2D uSceneDepth;
uniform sampler2D uBackDepth;
uniform vec3 uAbsorption;
uniform vec3 uTint;
uniform float uRefraction;
out vec4 outColour;

// Distance along the view axis of a depth-buffer value, for this projection.
float viewDistance(float depth) {
  float ndc = depth * 2.0 - 1.0;
  return uProjection[3][2] / (ndc + uProjection[2][2]);
}

void main() {
  vec3 n = normalize(vNormal);
  vec3 v = normalize(uEye - vWorld);
  if (dot(n, v) < 0.0) n = -n;
  vec2 uv = gl_FragCoord.xy / uViewportSize;
  float front = -vEyePosition.z;

  // Refraction: the opaque image, shifted along the surface normal as seen on screen.
  vec3 viewNormal = mat3(uView) * n;
  vec2 shifted = uv + viewNormal.xy * uRefraction;
  if (viewDistance(texture(uSceneDepth, shifted).r) < front) shifted = uv;  // never refract what is in front
  float behind = min(viewDistance(texture(uBackDepth, uv).r), viewDistance(texture(uSceneDepth, shifted).r));
  float path = max(behind - front, 0.0) * length(vEyePosition) / max(front, 1e-4);
  vec3 transmittance = exp(-uAbsorption * path);
  vec3 refracted = texture(uSceneColour, shifted).rgb * transmittance + uTint * (1.0 - transmittance);

  float cosine = max(dot(n, v), 0.0);
  float fresnel = 0.02 + 0.98 * pow(1.0 - cosine, 5.0);  // F0 = ((1.33 - 1) / (1.33 + 1))^2
  vec3 reflected = skyColour(reflect(-v, n));
  vec3 h = normalize(v + uSunDirection);
  float highlight = pow(max(dot(n, h), 0.0), 600.0) * 4.0 * sunVisibility(vLight, n);
  outColour = vec4(mix(refracted, reflected, fresnel) + kSunColour * highlight, 1.0);
}
