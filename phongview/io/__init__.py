"""Reading files (trimesh and the fast STL/PLY/OBJ paths), their materials and textures,
and writing outputs atomically."""
