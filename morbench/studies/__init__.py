"""Paper reproductions (Shen chapters 2, 3 and 5, Denery, Passeri, the scale family): code that
writes results/, importing the library and never imported by it."""
