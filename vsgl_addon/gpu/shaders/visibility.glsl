/* Visibility cluster → receiver visibility from the cube distance atlas: the GLSL twin of
 * core/visibility.pairwise_visibility (same texels and comparisons; VIS_MARGIN is written into
 * the source by gpu/visibility.py from core/visibility.py).
 * vis_atlas: R32F depths along each face's axis; vis_tab rows (c, ε), (ξ, R), (atlas origin of the map's
 * first face, 0, 0) per map (gpu/visibility.map_table). */

/* One lookup of the map at atlas origin org along the direction to the receiver at rel from the
 * centre (num = rel·n): blocked or not (core/visibility._tap). */
bool vis_tap(ivec2 org, vec3 rel, float num, vec3 n, float eps)
{
  vec3 w = rel;                              /* the lookup's direction */
  vec3 aw = abs(w);
  /* the face's (u, v, axis) components by swizzle: x → (y, z, x), y → (z, x, y), z → (x, y, z) */
  vec3 q = (aw.x >= aw.y && aw.x >= aw.z) ? w.yzx : (aw.y >= aw.z ? w.zxy : w.xyz);
  int a = (aw.x >= aw.y && aw.x >= aw.z) ? 0 : (aw.y >= aw.z ? 1 : 2);
  float major = abs(q.z);
  float sgn = q.z < 0.0 ? -1.0 : 1.0;
  float r = float(vis_res);
  float i = clamp(floor((q.x / major * 0.5 + 0.5) * r), 0.0, r - 1.0);
  float j = clamp(floor((q.y / major * 0.5 + 0.5) * r), 0.0, r - 1.0);
  vec3 lr = vec3((i + 0.5) / r * 2.0 - 1.0, (j + 0.5) / r * 2.0 - 1.0, sgn);   /* the ray, face frame */
  vec3 ray = a == 0 ? lr.zxy : (a == 1 ? lr.yzx : lr);
  float stored = texelFetch(vis_atlas, org + ivec2((2 * a + (q.z < 0.0 ? 1 : 0)) * vis_res + int(i), int(j)), 0).r;
  float r_f = sgn * (a == 0 ? rel.x : (a == 1 ? rel.y : rel.z));
  float den = dot(ray, n);
  float plane = den < -1e-6 ? num / den : 2.0 * r_f;
  plane = min(plane, 2.0 * r_f);
  /* a stored surface beyond the receiver's plane is not the receiver's: its own depth decides,
   * less a texel's width (core/visibility._tap) */
  bool beyond = stored > plane * (1.0 + VIS_MARGIN) + eps;
  float limit = beyond ? r_f * (1.0 - VIS_MARGIN - 2.0 / r) : plane * (1.0 - VIS_MARGIN);
  return stored < limit - eps;
}

/* V ∈ {0, 1} of a visibility cluster seen from map m at the receiver (x, n): the texel along the
 * direction from the map's centre to the receiver (core/visibility.pairwise_visibility). */
float pair_visibility(int m, vec3 x, vec3 n)
{
  ivec2 tp = ivec2(m % vis_tab_w, m / vis_tab_w);
  vec4 c4 = texelFetch(vis_tab, tp, 0);
  ivec2 org = ivec2(texelFetch(vis_tab, tp + ivec2(0, 2 * vis_tab_h), 0).xy + 0.5);
  vec4 behind = texelFetch(vis_tab, tp + ivec2(0, 3 * vis_tab_h), 0);
  if (dot(x, behind.xyz) < behind.w) {
    return 0.0;        /* behind the map's medoid (core/visibility.Maps.map_behind) */
  }
  vec3 rel = x - c4.xyz;
  return vis_tap(org, rel, dot(rel, n), n, c4.w) ? 0.0 : 1.0;
}
