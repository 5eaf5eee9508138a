"""Post-processing: figures of sample records and pictures of networks (no LAMMPS needed)."""
