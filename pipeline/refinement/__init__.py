"""A model's OKSM refined after the network: directions snapped onto the object frame's axes,
hinges checked against the clouds, and hinge lines fitted to them."""
