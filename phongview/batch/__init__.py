"""Many meshes from many views: the job and its resume rules (``job``), the inputs, one
supervisor for the local pool and Ray (``supervisor``), and ``render_many``."""
