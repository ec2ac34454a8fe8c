"""The physics: scenes and specimens (what is solved), the rod's equations and their variants.

Nothing here knows of a mesh or a solver: :mod:`.scene` holds the validated inputs
(:class:`Scene`, :class:`Segments`, :class:`Specimen`, :class:`Dynamics`), :mod:`.equations`
the dimensionless Kirchhoff rod with Taylor drag and weight as CasADi expressions, in the
smallest :class:`Variant` a scene needs.
"""
