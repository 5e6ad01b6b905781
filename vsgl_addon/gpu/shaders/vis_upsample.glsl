/* The visibility ratio at full resolution, multiplied into the diffuse and glossy outputs: the
 * GLSL twin of core/visibility.upsample_ratio (joint bilateral over the 3 × 3 blocks around the
 * pixel's own; ratio texels (R_d, R_g, representative x, y) from vis_ratio.glsl). */

void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  vec4 p4 = texelFetch(g_pos, px, 0);
  if (p4.w <= 0.5) {
    return;
  }
  vec3 p = p4.xyz;
  vec3 n = safe_normalize(texelFetch(g_nor, px, 0).xyz, vec3(0.0, 0.0, 1.0));
  ivec2 b = px / FACTOR;
  vec2 acc = vec2(0.0);
  float wsum = 0.0;
  /* FACTOR 1: every pixel its own block, nothing to upsample */
  int reach = FACTOR == 1 ? 0 : 1;
  for (int oy = -reach; oy <= reach; oy++) {
    for (int ox = -reach; ox <= reach; ox++) {
      ivec2 q = b + ivec2(ox, oy);
      if (q.x < 0 || q.y < 0 || q.x >= bsize.x || q.y >= bsize.y) {
        continue;
      }
      vec4 r = texelFetch(ratio, q, 0);
      if (r.z < 0.0) {
        continue;
      }
      ivec2 rp = ivec2(r.zw + 0.5);
      vec2 dpx = vec2(rp - px);
      vec3 dp = texelFetch(g_pos, rp, 0).xyz - p;
      float dist = length(dp);
      float s = abs(dot(dp, n)) / max(dist, 1e-30);
      float c = max(dot(n, safe_normalize(texelFetch(g_nor, rp, 0).xyz, vec3(0.0, 0.0, 1.0))), 0.0);
      float c2 = c * c;
      float c4 = c2 * c2;
      float wq = exp(-dot(dpx, dpx) / (2.0 * float(FACTOR * FACTOR))) * c4 * c4 * exp(-(s / 0.1) * (s / 0.1));
      acc += wq * r.xy;
      wsum += wq;
    }
  }
  vec4 own = texelFetch(ratio, b, 0);
  vec2 rr = wsum > 1e-6 ? acc / wsum : (own.z >= 0.0 ? own.xy : vec2(1.0));
  imageStore(out_diffuse, px, vec4(imageLoad(out_diffuse, px).rgb * rr.x, 1.0));
  imageStore(out_glossy, px, vec4(imageLoad(out_glossy, px).rgb * rr.y, 1.0));
}
