/* Shadow depth of one RSM face (core/direct.shadow): the distance of the texel's surface to the
 * face's eye, or its depth along a sun's axis (eye.w = 1); EMPTY where the face saw nothing
 * (position w = 0: no surface; w = 0.25 marks a surface of another receiver class, gpu/raster.py).
 * COPY: place a finished tile into the frame's shadow atlas at `offset`. */
void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= res || px.y >= res) {
    return;
  }
#if COPY
  imageStore(dst, px + offset, texelFetch(src, px, 0));
#else
  vec4 p = texelFetch(src, px, 0);
  float d = EMPTY;
  if (p.w > 0.0) {
    d = eye.w > 0.5 ? dot(p.xyz, axis.xyz) : length(p.xyz - eye.xyz);
  }
  imageStore(dst, px + offset, vec4(d, 0.0, 0.0, 0.0));
#endif
}
