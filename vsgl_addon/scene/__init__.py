"""Scene export: Blender data → plain arrays (the only place that reads ``bpy`` data for a frame)."""
