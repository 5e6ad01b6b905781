"""GPU stages through Blender's ``gpu`` module (only usable inside ``render()`` with a GPU context)."""
