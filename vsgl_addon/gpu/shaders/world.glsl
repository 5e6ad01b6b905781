/* The world's equirectangular radiance (rows from -Z up, scene/world.directions) in a
 * direction: the GLSL twin of core/direct.equirect_lookup (nearest texel). */
vec3 world_lookup(vec3 d)
{
  ivec2 sz = textureSize(world_env, 0);
  float u = 0.5 - atan(d.y, d.x) / TWO_PI_F;
  float v = 0.5 + asin(clamp(d.z, -1.0, 1.0)) / M_PI_F;
  ivec2 q = clamp(ivec2(int(u * float(sz.x)), int(v * float(sz.y))), ivec2(0), sz - 1);
  return texelFetch(world_env, q, 0).rgb;
}
