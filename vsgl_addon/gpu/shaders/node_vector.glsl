/* Normal Map, Bump, Fresnel and Layer Weight (scene/nodes/vector.py), after Cycles
 * kernel/svm/tex_coord.h (svm_node_normal_map), bump.h / displace.h (svm_node_set_bump) and
 * fresnel.h. */

/* tangent space: the map's (2c − 1) in the frame (T, ±N×T, N) of the mesh's tangent attribute */
vec3 node_normal_map_tangent(vec3 color, vec4 tangent)
{
  vec3 c = 2.0 * color - 1.0;
  vec3 t = tangent.xyz;
  t = node_safe_normalize(t - dot(t, g_N) * g_N);
  if (dot(t, t) == 0.0) {
    return g_N;
  }
  vec3 b = (tangent.w < 0.0 ? -1.0 : 1.0) * cross(g_N, t);
  return node_safe_normalize(c.x * t + c.y * b + c.z * g_N);
}

/* object / world space: (2c − 1), the Blender spaces with y and z negated, in that space */
vec3 node_normal_map_space(vec3 color, bool blender, bool object_space)
{
  vec3 c = 2.0 * color - 1.0;
  if (blender) {
    c = vec3(c.x, -c.y, -c.z);
  }
  vec3 n = object_space ? node_normal_to_world(c) : node_safe_normalize(c);
  return g_back > 0.5 ? -n : n;
}

vec3 node_normal_map_strength(vec3 n, float strength)
{
  if (strength != 1.0) {
    n = node_safe_normalize(g_N + (n - g_N) * max(strength, 0.0));
  }
  return dot(n, n) > 0.0 ? n : g_N;
}

/* Cycles' surface differential of a shading point (util/differential.h differential_from_compact):
 * the pixel footprint (the mean length of the screen derivatives of P) along the two orthonormal
 * tangents make_orthonormals builds from the true normal; i = 0: dx, 1: dy */
vec3 node_bump_differential(vec3 p, int i)
{
  vec3 n = g_Ng;
  vec3 a = (n.x != n.y || n.x != n.z) ? vec3(n.z - n.y, n.x - n.z, n.y - n.x) :
                                         vec3(n.z - n.y, n.x + n.z, -n.y - n.x);
  a = node_safe_normalize(a);
  vec3 t = i == 0 ? a : cross(n, a);
  return 0.5 * (length(dFdx(p)) + length(dFdy(p))) * t;
}

/* (α, β) with d = α ∂P/∂x + β ∂P/∂y for a tangent step d: the same step in screen units, which
 * moves the UVs and attributes by α ∂/∂x + β ∂/∂y */
vec2 node_bump_screen_coefficients(vec3 p, vec3 d)
{
  vec3 px = dFdx(p);
  vec3 py = dFdy(p);
  float a = dot(px, px), b = dot(px, py), c = dot(py, py);
  float det = a * c - b * b;
  if (!(abs(det) > 0.0)) {
    return vec2(0.0);
  }
  vec2 r = vec2(dot(d, px), dot(d, py));
  return vec2(c * r.x - b * r.y, a * r.y - b * r.x) / det;
}

/* Cycles' bump (kernel/svm/displace.h svm_node_set_bump): heights hc at the shading point and
 * hx, hy at the points moved by dpdx, dpdy (Filter Width × the differentials above);
 * R_x = dpdy × N, R_y = N × dpdx, n' = |det| N − d·sign(det)((hx − hc) R_x + (hy − hc) R_y),
 * blended with N by the strength (≥ 0) */
vec3 node_bump(float hc, float hx, float hy, vec3 dpdx, vec3 dpdy, float strength, float dist, vec3 n)
{
  vec3 rx = cross(dpdy, n);
  vec3 ry = cross(n, dpdx);
  float det = dot(dpdx, rx);
  vec3 grad = (hx - hc) * rx + (hy - hc) * ry;
  vec3 out_n = node_safe_normalize(abs(det) * n - dist * sign(det) * grad);
  if (dot(out_n, out_n) == 0.0) {
    return n;
  }
  strength = max(strength, 0.0);
  vec3 m = node_safe_normalize(strength * out_n + (1.0 - strength) * n);
  return dot(m, m) > 0.0 ? m : n;
}

/* Fresnel reflectance of an unpolarised dielectric at cos θ (Cycles fresnel_dielectric_cos) */
float node_fresnel_dielectric_cos(float cosi, float eta)
{
  float c = abs(cosi);
  float g = eta * eta - 1.0 + c * c;
  if (g > 0.0) {
    g = sqrt(g);
    float a = (g - c) / (g + c);
    float b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    return 0.5 * a * a * (1.0 + b * b);
  }
  return 1.0;
}

float node_fresnel(float ior, vec3 n)
{
  float eta = max(ior, 1e-5);
  eta = g_back > 0.5 ? 1.0 / eta : eta;
  return node_fresnel_dielectric_cos(dot(g_I, n), eta);
}

float node_layer_fresnel(float blend, vec3 n)
{
  float eta = max(1.0 - blend, 1e-5);
  eta = g_back > 0.5 ? eta : 1.0 / eta;
  return node_fresnel_dielectric_cos(dot(g_I, n), eta);
}

float node_layer_facing(float blend, vec3 n)
{
  float f = abs(dot(g_I, n));
  if (blend != 0.5) {
    blend = clamp(blend, 0.0, 1.0 - 1e-5);
    blend = blend < 0.5 ? 2.0 * blend : 0.5 / (1.0 - blend);
    f = pow(f, blend);
  }
  return 1.0 - f;
}
