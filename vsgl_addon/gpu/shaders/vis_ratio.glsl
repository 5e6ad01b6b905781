/* The visibility ratio per block of FACTOR × FACTOR pixels: the GLSL twin of
 * core/visibility.visibility_ratio at core/visibility.block_representatives' pixel. One
 * invocation per block loops over every visibility cluster; out (R_d, R_g, representative pixel x, y), or
 * (1, 1, −1, −1) for an empty block. VSGL table rows as shade.glsl (gpu/shade.vsgl_table), and
 * row 7 each cluster's behind plane (n̄, d). */

/* The ratio's weights of the visibility cluster at table position tp for the receiver (x, n),
 * reflection SG (rz, eta_r) (core/visibility.ratio_weights): the diffuse one as the pg2015
 * shading's (Eq. 3, the cluster's clamped-cosine emission), the glossy one SG × SG × the
 * receiver's cosine at the product's axis. */
void ratio_weights(ivec2 tp, vec3 x, vec3 n, vec3 rz, float eta_r, bool front, out float wd, out float wg)
{
  vec4 t0 = texelFetch(vsgl_tab, tp, 0);
  vec4 t1 = texelFetch(vsgl_tab, tp + ivec2(0, tab_h), 0);
  vec4 t2 = texelFetch(vsgl_tab, tp + ivec2(0, 2 * tab_h), 0);
  vec3 omega, xi;
  float var_t, eta_v, kappa, log_a;
  vsgl_incident(t0, t1, x, n, var_floor, omega, var_t, eta_v, xi, kappa, log_a);
  int code = int(t2.w + 0.5);
  bool diffuse = (code & 1) == 0;
  float cos_e = dot(omega, t1.xyz);
  if (diffuse) {
    vec4 t3 = texelFetch(vsgl_tab, tp + ivec2(0, 3 * tab_h), 0);
    wd = sg_integral(eta_v) * lambert_cluster_emission(cos_e, t1.w) * max(dot(n, omega), 0.0);
    float ratio = t3.y * max(cos_e, 0.0) * exp(t3.z * (1.0 - cos_e)) + (1.0 - t3.x);
    log_a += log(max(ratio, 1e-30));
  }
  else {
    wd = exp(log_a) * sg_integral(kappa) * max(dot(n, xi), 0.0);
  }
  wd = finite_weight(wd / (M_PI_F * var_t));
  vec3 xi2;
  float k2, la2;
  sg_product(rz, eta_r, xi, kappa, xi2, k2, la2);
  wg = front ? exp(log_a + la2) * sg_integral(k2) * max(dot(n, xi2), 0.0) : 0.0;
  float lum = (t2.r + t2.g + t2.b) / 3.0;
  wd = finite_weight(wd * lum);
  wg = finite_weight(wg * lum / var_t);
}

void main()
{
  ivec2 b = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, row0);
  if (b.x >= bsize.x || b.y >= bsize.y) {
    return;
  }
  bool found = false;
  ivec2 px = ivec2(0);
  for (int dy = 0; dy < FACTOR && !found; dy++) {
    for (int dx = 0; dx < FACTOR && !found; dx++) {
      ivec2 p = b * FACTOR + ivec2(dx, dy);
      if (p.x < size.x && p.y < size.y && texelFetch(g_pos, p, 0).w > 0.5) {
        found = true;
        px = p;
      }
    }
  }
  if (!found) {
    imageStore(out_ratio, b, vec4(1.0, 1.0, -1.0, -1.0));
    return;
  }
  vec3 x, n, v;
  load_receiver(px, x, n, v);
  float alpha = clamp(texelFetch(g_spec, px, 0).w, ALPHA_MIN, 1.0);
  vec3 rx, ry, rz;
  float lx, ly;
  reflection_asg(n, v, alpha, rx, ry, rz, lx, ly);
  float eta_r = 2.0 * sqrt(lx * ly);
  bool front = dot(n, v) > 0.0;
  float wd, wg;
  ivec2 tp = ivec2(0, 0);
  float nd = 0.0, dd = 0.0, ng = 0.0, dg = 0.0;
  for (int k = 0; k < k_count; k++) {
    ratio_weights(tp, x, n, rz, eta_r, front, wd, wg);
    if (wd > 0.0 || wg > 0.0) {
      vec4 t4 = texelFetch(vsgl_tab, tp + ivec2(0, 4 * tab_h), 0);
      vec4 t7 = texelFetch(vsgl_tab, tp + ivec2(0, 7 * tab_h), 0);
      /* nothing behind the cluster (core/visibility.behind_planes), else its map's texel */
      float vis = dot(x, t7.xyz) < t7.w ? 0.0 : pair_visibility(int(t4.x + 0.5), x, n);
      nd += vis * wd;
      dd += wd;
      ng += vis * wg;
      dg += wg;
    }
    tp.x += 1;
    if (tp.x == tab_w) {
      tp = ivec2(0, tp.y + 1);
    }
  }
  imageStore(out_ratio, b, vec4(dd > 0.0 ? clamp(nd / dd, 0.0, 1.0) : 1.0,
                                dg > 0.0 ? clamp(ng / dg, 0.0, 1.0) : 1.0, vec2(px)));
}
