/* VSGL → receiver visibility from the cube distance atlas: the GLSL twin of
 * core/visibility.pair_visibility (same taps, texels and comparisons; the tap constants VIS_SEARCH
 * and VIS_PCF are written into the source by gpu/shade.py from core/visibility.py).
 * vis_atlas: R32F radial distances; vis_tab rows (c, ε), (ξ, R) per map (gpu/visibility.map_table). */

/* The atlas texel of map m seen along w, and the texel centre's direction. */
ivec2 vis_texel(int m, vec3 w, out vec3 wc)
{
  vec3 aw = abs(w);
  int a = (aw.x >= aw.y && aw.x >= aw.z) ? 0 : (aw.y >= aw.z ? 1 : 2);
  float major = a == 0 ? aw.x : (a == 1 ? aw.y : aw.z);
  float comp = a == 0 ? w.x : (a == 1 ? w.y : w.z);
  int face = 2 * a + (comp < 0.0 ? 1 : 0);
  vec3 U = a == 0 ? vec3(0.0, 1.0, 0.0) : (a == 1 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0));
  vec3 V = a == 0 ? vec3(0.0, 0.0, 1.0) : (a == 1 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0));
  vec3 D = vec3(0.0);
  D[a] = comp < 0.0 ? -1.0 : 1.0;
  float r = float(vis_res);
  float i = clamp(floor((dot(w, U) / major * 0.5 + 0.5) * r), 0.0, r - 1.0);
  float j = clamp(floor((dot(w, V) / major * 0.5 + 0.5) * r), 0.0, r - 1.0);
  wc = normalize(D + ((i + 0.5) / r * 2.0 - 1.0) * U + ((j + 0.5) / r * 2.0 - 1.0) * V);
  int tile = 6 * m + face;
  return ivec2((tile % vis_tiles_x) * vis_res + int(i), (tile / vis_tiles_x) * vis_res + int(j));
}

/* Whether the tap along w blocks the receiver (x, n) at distance r from the centre c: the stored
 * distance against the receiver's tangent plane along the texel centre's direction. */
bool vis_blocked(int m, vec3 c, float eps, vec3 w, vec3 x, vec3 n, float r, out float stored)
{
  vec3 wc;
  stored = texelFetch(vis_atlas, vis_texel(m, w, wc), 0).r;
  float den = dot(wc, n);
  float plane = den < -1e-6 ? dot(x - c, n) / den : 2.0 * r;
  plane = clamp(plane, 0.5 * r, 2.0 * r);
  return stored < plane * (1.0 - VIS_MARGIN) - eps;
}

/* V ∈ [0, 1] of the VSGL filtered from map m with variance var, at the receiver (x, n). */
float pair_visibility(int m, float var, vec3 x, vec3 n)
{
  ivec2 tp = ivec2(m % vis_tab_w, m / vis_tab_w);
  vec4 c4 = texelFetch(vis_tab, tp, 0);
  vec3 rel = x - c4.xyz;
  float r = sqrt(max(dot(rel, rel), 1e-30));
  vec3 w0 = rel / r;
  vec3 t1, t2;
  onb_duff(w0, t1, t2);
  float sig = sqrt(max(var, 0.0));
  float dtheta = 2.0 / float(vis_res);
  float theta_s = min(VIS_SEARCH_SIGMAS * sig / r + 2.0 * dtheta, VIS_SEARCH_MAX);
  float hits = 0.0;
  float depth = 0.0;
  for (int k = 0; k < VIS_SEARCH_N; k++) {
    vec3 w = normalize(w0 + theta_s * (VIS_SEARCH[k].x * t1 + VIS_SEARCH[k].y * t2));
    float s;
    if (vis_blocked(m, c4.xyz, c4.w, w, x, n, r, s)) {
      hits += 1.0;
      depth += s;
    }
  }
  if (hits == 0.0) {
    return 1.0;
  }
  float zb = max(depth / hits, 1e-9);
  float sigma_sm = clamp(sig * max(r - zb, 0.0) / (r * zb), 0.5 * dtheta, VIS_SEARCH_MAX);
  float lit = 0.0;
  for (int k = 0; k < VIS_PCF_N; k++) {
    vec3 w = normalize(w0 + sigma_sm * (VIS_PCF[k].x * t1 + VIS_PCF[k].y * t2));
    float s;
    if (!vis_blocked(m, c4.xyz, c4.w, w, x, n, r, s)) {
      lit += 1.0;
    }
  }
  return lit / float(VIS_PCF_N);
}
