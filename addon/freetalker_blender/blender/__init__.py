"""Everything that imports bpy: properties, operators, panels, rig, keyframes, sound strips, compat, CLI."""
