"""An LAGR eye computer: stereo terrain and colour traversability at 4 Hz."""
