"""Figures (matplotlib) and the animation of the arm (pygame window, GIF/MP4 export). Only the
application layer imports these, so the numerical parts never load a plotting library."""
