"""fragdem: deformable discrete elements for fragmenting geomaterials.

Implements Selvadurai & Sepehr (1999), "Discrete element modelling of fragmentable
geomaterials with size dependent strength", in 2-D plane strain.
"""

__version__ = "0.1.0"
