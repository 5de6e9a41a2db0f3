"""Contact laws: parameters, the physics of one binary collision, and how each engine applies
them."""
