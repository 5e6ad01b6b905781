/* Copies the fixed grid of sample pixels (core/culling.sample_pixels) of one texture into a
 * grid-sized texture: the G-buffer that estimates L_ref. */
void main()
{
  ivec2 g = ivec2(gl_GlobalInvocationID.xy);
  if (g.x >= grid.x || g.y >= grid.y) {
    return;
  }
  ivec2 px = ((2 * g + 1) * size) / (2 * grid);
  imageStore(dst, g, texelFetch(src, px, 0));
}
