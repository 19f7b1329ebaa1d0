"""Residual generators and their training: the ATDNN, the linear wheel model, the GRU
rival and the physics observer, as blocks and files; the training data and recipes."""
