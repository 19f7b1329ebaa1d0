"""The studies of the thesis's chapter 4 and beyond: one axis, three coupled axes,
attitude summaries and the operating-envelope evaluation."""
