"""DEM pore-water pressure with water elements (Cui, Chan & Nouri 2017) on LAMMPS."""
