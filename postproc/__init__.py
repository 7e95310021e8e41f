"""Post-processing on records and files; never imports LAMMPS."""
