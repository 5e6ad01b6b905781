/* The camera G-buffer pixel px as a receiver: false where it is not covered. Frame-local position
 * p, unit normal n, unit direction v to the eye — from the eye uniforms (VIEW_FROM_EYE, as the
 * raster saw it) or from a view texture. Shared by shade.glsl and tile_stats.glsl. */
bool load_receiver(ivec2 px, out vec3 p, out vec3 n, out vec3 v)
{
  vec4 p4 = texelFetch(g_pos, px, 0);
  p = p4.xyz;
  n = vec3(0.0, 0.0, 1.0);
  v = n;
  if (p4.w <= 0.5) {
    return false;
  }
  n = safe_normalize(texelFetch(g_nor, px, 0).xyz, vec3(0.0, 0.0, 1.0));
#if VIEW_FROM_EYE
  v = eye.w > 0.5 ? -eye_axis.xyz : safe_normalize(eye.xyz - p, vec3(0.0, 0.0, 1.0));
#else
  v = safe_normalize(texelFetch(g_view, px, 0).xyz, vec3(0.0, 0.0, 1.0));
#endif
  return true;
}
