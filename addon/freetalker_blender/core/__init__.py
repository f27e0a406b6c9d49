"""bpy-free logic of the add-on: segments and timelines, Z-up conversion, pose maths, keyframe arrays, bone maps."""
