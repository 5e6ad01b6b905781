/* VSGL → receiver visibility from the cube distance atlas: the GLSL twin of
 * core/visibility.pair_visibility (same taps, texels and comparisons; the tap constants VIS_SEARCH
 * and VIS_PCF are written into the source by gpu/shade.py from core/visibility.py).
 * vis_atlas: R32F depths along each face's axis; vis_tab rows (c, ε), (ξ, R), (atlas origin of the map's
 * first face, 0, 0) per map (gpu/visibility.map_table). */

/* One tap of map m along (unnormalised) w for the receiver at rel from the centre (num = rel·n):
 * blocked or not, the stored axial depth and the texel's ray (core/visibility._tap). */
bool vis_tap(ivec2 org, vec3 w, vec3 rel, float num, vec3 n, float eps, out float stored, out vec3 ray)
{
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
  ray = a == 0 ? lr.zxy : (a == 1 ? lr.yzx : lr);
  stored = texelFetch(vis_atlas, org + ivec2((2 * a + (q.z < 0.0 ? 1 : 0)) * vis_res + int(i), int(j)), 0).r;
  float r_f = sgn * (a == 0 ? rel.x : (a == 1 ? rel.y : rel.z));
  float den = dot(ray, n);
  float plane = den < -1e-6 ? num / den : 2.0 * r_f;
  plane = min(plane, 2.0 * r_f);
  return stored < plane * (1.0 - VIS_MARGIN) - eps;
}

/* V ∈ [0, 1] of the VSGL filtered from map m with variance var, at the receiver (x, n). */
float pair_visibility(int m, float var, vec3 x, vec3 n)
{
  ivec2 tp = ivec2(m % vis_tab_w, m / vis_tab_w);
  vec4 c4 = texelFetch(vis_tab, tp, 0);
  ivec2 org = ivec2(texelFetch(vis_tab, tp + ivec2(0, 2 * vis_tab_h), 0).xy + 0.5);
  vec3 rel = x - c4.xyz;
  float r = sqrt(max(dot(rel, rel), 1e-30));
  vec3 w0 = rel / r;
  float num = dot(rel, n);
  vec3 t1, t2;
  onb_duff(w0, t1, t2);
  float sig = sqrt(max(var, 0.0));
  float dtheta = 2.0 / float(vis_res);
  float theta_s = min(VIS_SEARCH_SIGMAS * sig / r + 2.0 * dtheta, VIS_SEARCH_MAX);
  float hits = 0.0;
  float depth = 0.0;
  float s;
  vec3 ray;
  for (int k = 0; k < VIS_SEARCH_N; k++) {
    if (vis_tap(org, w0 + theta_s * (VIS_SEARCH[k].x * t1 + VIS_SEARCH[k].y * t2), rel, num, n, c4.w, s, ray)) {
      hits += 1.0;
      depth += s * length(ray);            /* radial blocker distance */
    }
  }
  /* none blocked: lit; all blocked: the umbra (PCSS) */
  if (hits == 0.0 || hits == float(VIS_SEARCH_N)) {
    return hits == 0.0 ? 1.0 : 0.0;
  }
  float zb = max(depth / hits, 1e-9);
  float sigma_sm = clamp(sig * max(r - zb, 0.0) / (r * zb), 0.5 * dtheta, VIS_SEARCH_MAX);
  float lit = 0.0;
  for (int k = 0; k < VIS_PCF_N; k++) {
    if (!vis_tap(org, w0 + sigma_sm * (VIS_PCF[k].x * t1 + VIS_PCF[k].y * t2), rel, num, n, c4.w, s, ray)) {
      lit += 1.0;
    }
  }
  return lit / float(VIS_PCF_N);
}
