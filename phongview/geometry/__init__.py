"""Mesh data (``Mesh``, ``Surface``, ``Texture``) and the array passes on it: normals,
topology, triangle order, test shapes. No GL, no file reading."""
