"""TensorDict keys the chapter-5 grasp data adds to the dataset schema (tensorsyn.data.schema)."""

OBJECT_TYPE = "object_type"  # one-hot over the generation's objects (the thesis' 9-dim O_t)
OBJECT_AXIS = "object_axis"  # canonical object axis (0, 1, 2) aligned with the opposition axis
