/* Per-tile bounds of the camera G-buffer: the GLSL twin of core/culling.tile_stats. One
 * invocation per tile walks its TILE × TILE pixels twice — the bounding box, the sums of normals
 * and of mirror directions and the α, n·v and colour extremes, then the cones' smallest cosines
 * about the summed axes. (No shared-memory tree: its barriers cost more than the 256 texel reads
 * on a CPU rasterizer, and a frame has thousands of tiles to keep a GPU busy.) Output rows
 * (TAB_AT layout): 0 (centre, radius), 1 (normal axis, half-angle), 2 (mirror axis, half-angle),
 * 3 (n·v min, α min, α max, covered count), 4 (albedo max, specular max, front count, 0). */

float max3(vec3 c) { return max(max(c.r, c.g), c.b); }

/* one pixel of the tile: false when it is outside the image or not covered */
bool load(ivec2 px, out vec3 p, out vec3 n, out vec3 v)
{
  p = vec3(0.0);
  n = vec3(0.0, 0.0, 1.0);
  v = n;
  return px.x < size.x && px.y < size.y && load_receiver(px, p, n, v);
}

vec3 mirror(vec3 n, vec3 v) { return safe_normalize(2.0 * dot(n, v) * n - v, vec3(0.0, 0.0, 1.0)); }

void main()
{
  ivec2 tile = ivec2(gl_GlobalInvocationID.xy);
  ivec2 tiles = (size + TILE - 1) / TILE;
  if (tile.x >= tiles.x || tile.y >= tiles.y) {
    return;
  }
  ivec2 base = tile * TILE;
  vec3 lo = vec3(FLT_MAX), hi = vec3(-FLT_MAX), ns = vec3(0.0), zs = vec3(0.0);
  float count = 0.0, fcount = 0.0, nv_min = 1.0, a_min = 1.0, a_max = ALPHA_MIN;
  float rho_d = 0.0, rho_s = 0.0;
  vec3 p, n, v;
  for (int j = 0; j < TILE * TILE; j++) {
    ivec2 px = base + ivec2(j % TILE, j / TILE);
    if (!load(px, p, n, v)) {
      continue;
    }
    vec4 spec = texelFetch(g_spec, px, 0);
    vec4 alb = texelFetch(g_albedo, px, 0);
    float alpha = clamp(spec.w, ALPHA_MIN, 1.0);
    /* a coat lobe (albedo.w factor, normal.w alpha) widens the tile's alpha range and adds its
     * factor to the specular bound (core/culling.tile_statistics) */
    float alpha_c = alb.w > 0.0 ? clamp(texelFetch(g_nor, px, 0).w, ALPHA_MIN, 1.0) : alpha;
    float nv = dot(n, v);
    count += 1.0;
    lo = min(lo, p);
    hi = max(hi, p);
    ns += n;
    a_min = min(a_min, min(alpha, alpha_c));
    a_max = max(a_max, max(alpha, alpha_c));
    rho_d = max(rho_d, max3(alb.rgb));
    /* the base lobe's Fresnel per light direction is at most fresnel_ratio_bound times its
     * lobe average (core/principled.fresnel_ratio_bound) */
    vec4 fr = texelFetch(g_fres, px, 0);
    float r_max = fr.x + max(fr.y, 0.0) + max(fr.z, 0.0) + max(fr.w, 0.0) * 0.05664911345427;
    rho_s = max(rho_s, max3(spec.rgb) * r_max + max(alb.w, 0.0));
    if (nv > 0.0) {
      fcount += 1.0;
      zs += mirror(n, v);
      nv_min = min(nv_min, nv);
    }
  }
  vec3 n_axis = safe_normalize(ns, vec3(0.0, 0.0, 1.0));
  vec3 z_axis = safe_normalize(zs, vec3(0.0, 0.0, 1.0));
  float n_cos = 1.0, z_cos = 1.0;
  for (int j = 0; j < TILE * TILE; j++) {
    if (!load(base + ivec2(j % TILE, j / TILE), p, n, v)) {
      continue;
    }
    n_cos = min(n_cos, dot(n, n_axis));
    if (dot(n, v) > 0.0) {
      z_cos = min(z_cos, dot(mirror(n, v), z_axis));
    }
  }
  int t = tile.y * tiles.x + tile.x;
  vec3 c = count > 0.0 ? 0.5 * (lo + hi) : vec3(0.0);
  float r = count > 0.0 ? 0.5 * length(hi - lo) : 0.0;
  /* a degenerate mean (opposed vectors) spans the whole sphere */
  float n_half = length(ns) > 1e-6 * max(count, 1.0) ? acos(clamp(n_cos, -1.0, 1.0)) : M_PI_F;
  float z_half = length(zs) > 1e-6 * max(fcount, 1.0) ? acos(clamp(z_cos, -1.0, 1.0)) : M_PI_F;
  imageStore(stats_out, TAB_AT(t, 0, st_w, st_h), vec4(c, r));
  imageStore(stats_out, TAB_AT(t, 1, st_w, st_h), vec4(n_axis, n_half));
  imageStore(stats_out, TAB_AT(t, 2, st_w, st_h), vec4(z_axis, z_half));
  imageStore(stats_out, TAB_AT(t, 3, st_w, st_h), vec4(nv_min, a_min, a_max, count));
  imageStore(stats_out, TAB_AT(t, 4, st_w, st_h), vec4(max(rho_d, 0.0), max(rho_s, 0.0), fcount, 0.0));
}
