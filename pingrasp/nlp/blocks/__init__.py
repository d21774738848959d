"""The blocks of the grasp NLP, one concept per module (see :mod:`.base`)."""
