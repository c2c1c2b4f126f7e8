"""Contact: penalty interaction of boundary nodes with the rigid indenter and between bodies (fragments)."""
