"""The Phong model on the CPU in float64: transforms, framing, colour, shader variants and
the reference renderer that defines every image."""
