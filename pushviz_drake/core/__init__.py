"""The paper's mathematics as pure NumPy functions.

Nothing in this package imports pydrake. Image quantities are expressed in the right-handed
image frame (x right, y up, i.e. pixel v negated, see :func:`angles.pixel_to_image`).
"""
