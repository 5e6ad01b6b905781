/* The presented image (frame/backend.NumPy.direct is its twin): direct + indirect + emission on geometry, the
 * world behind it (core/direct.equirect_lookup along the pixel's view ray) unless transparent;
 * alpha = coverage when transparent, else 1. size = (width, height, flags, 0), flags = 1·(has world)
 * + 2·(transparent) + 4·(has indirect). */

void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  bool world = (size.z & 1) != 0, transparent = (size.z & 2) != 0, indirect = (size.z & 4) != 0;
  bool covered = texelFetch(g_pos, px, 0).w > 0.5;
  vec3 c = vec3(0.0);
  if (covered) {
    c = texelFetch(direct_d, px, 0).rgb + texelFetch(direct_g, px, 0).rgb + texelFetch(g_emit, px, 0).rgb;
    if (indirect) {
      c += texelFetch(ind_d, px, 0).rgb + texelFetch(ind_g, px, 0).rgb;
    }
  }
  else if (world && !transparent) {
    vec2 ndc = (vec2(px) + 0.5) / vec2(size.xy) * 2.0 - 1.0;
    vec4 far = inv_view_proj * vec4(ndc, 1.0, 1.0);
    vec3 d = eye.w > 0.5 ? eye_axis.xyz : far.xyz / far.w - eye.xyz;
    c = world_lookup(safe_normalize(d, eye_axis.xyz));
  }
  if (any(isnan(c)) || any(isinf(c))) {   /* no NaN or Inf reaches the image */
    c = vec3(0.0);
  }
  c = max(c, vec3(0.0));
  imageStore(out_image, px, vec4(c, transparent ? (covered ? 1.0 : 0.0) : 1.0));
}
