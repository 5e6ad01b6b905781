/* The planar model's near-field diffuse term (core/planar.py), shared by shade.glsl and
 * vis_ratio.glsl: a flat cluster's box (t5 = (e1, a1), t6 = (n̄, a2): gpu/shade.vsgl_table rows
 * 5–6) seen from the receiver (x, n), and its share by distance. Needs FRONT_MIN, NEAR_FULL,
 * NEAR_NONE (core/planar's constants) and sg_lib.glsl. */

/* core/planar._edge_term: Lambert's term of the edge p -> q seen from the receiver */
float edge_term(vec3 p, vec3 q, vec3 n)
{
  vec3 c = cross(p, q);
  float s = length(c);
  return s > 0.0 ? atan(s, dot(p, q)) * dot(n, c) / s : 0.0;
}

/* core/planar.box_diffuse: F/π, the projected solid angle over π that the receiver (x, n) sees of
 * the box (t5 = (e1, a1), t6 = (n̄, a2)) about mu, clipped to its upper hemisphere: the edges cut
 * at its tangent plane plus the horizon edge from where the outline leaves to where it returns */
float box_diffuse(vec3 x, vec3 n, vec3 mu, vec4 t5, vec4 t6)
{
  vec3 rel = x - mu;
  float front = clamp(dot(rel, t6.xyz) / (FRONT_MIN * max(max(t5.w, t6.w), FLT_MIN)), 0.0, 1.0);
  if (front <= 0.0) {
    return 0.0;     /* behind the plane (one-sided) */
  }
  vec3 u = t5.w * t5.xyz;
  vec3 w = t6.w * cross(t6.xyz, t5.xyz);
  vec3 p[4] = vec3[4](-u - w - rel, u - w - rel, u + w - rel, -u + w - rel);
  float total = 0.0;
  vec3 leave = vec3(0.0);
  vec3 enter = vec3(0.0);
  int up = 0;
  for (int i = 0; i < 4; i++) {
    vec3 a = p[i];
    vec3 b = p[(i + 1) & 3];
    float sa = dot(a, n);
    float sb = dot(b, n);
    up += sa > 0.0 ? 1 : 0;
    if (sa > 0.0 && sb > 0.0) {
      total += edge_term(a, b, n);
    }
    else if (sa > 0.0 || sb > 0.0) {
      vec3 cut = a + (sa / (sa - sb)) * (b - a);
      if (sa > 0.0) {
        total += edge_term(a, cut, n);
        leave = cut;
      }
      else {
        total += edge_term(cut, b, n);
        enter = cut;
      }
    }
  }
  if (up > 0 && up < 4) {
    total += edge_term(leave, enter, n);
  }
  return min(0.5 * abs(total) / M_PI_F, 1.0) * front;
}

/* core/planar.near_weight: the box diffuse's share at distance d from the box's mean */
float near_weight(float d, float a1, float a2)
{
  float r = sqrt(a1 * a1 + a2 * a2);
  float num = NEAR_NONE * r - d;
  if (num <= 0.0) {
    return 0.0;
  }
  float t = min(num / ((NEAR_NONE - NEAR_FULL) * r), 1.0);
  return t * t * (3.0 - 2.0 * t);
}
