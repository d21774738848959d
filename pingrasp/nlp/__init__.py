"""The grasp NLP: named blocks (:mod:`.blocks`), their layout, the problem, its start, options."""
