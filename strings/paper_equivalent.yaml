# A uniform string whose lumped two-inertia equivalent is the paper's Table 1 pendulum
# (Abdulgalil & Siguerdidjane 2004, parameters of Serrarens et al. 1998):
#   static stiffness  k  = G J / L                  = 473 N m/rad   (J = pi (OD^4 - ID^4) / 32)
#   bit-end inertia   J1 = bit lump + rho J L / 3   = 374 kg m^2    (Rayleigh: a third of the pipe's own inertia)
#   top inertia       J2 = the top drive            = 2122 kg m^2,  C2 = 425 N m s/rad at the top, C1 = 0.5 at the bit
# With 3 1/2" drill pipe (13.3 lb/ft: OD 88.9 mm, ID 70.2 mm, API 5DP) and steel (G 79.3 GPa, rho 7850):
#   J = 3.7478e-06 m^4, L = G J / 473 = 628.337 m, pipe inertia rho J L = 18.486 kg m^2, bit lump 374 - 18.486/3.
# The pipe is light next to J1, so the string's first mode is the pendulum's (within 0.1 %): see docs/string.md.
# Vertical well, no wellbore friction: the rock's T_lob at the bit is the only friction, as in the paper.
string:
  description: uniform 3.5-inch string equivalent to the paper's Table 1 two-inertia model
  sources:
    - "Abdulgalil & Siguerdidjane 2004, Table 1 (J1, J2, C1, C2, k)"
    - "API Spec 5DP / RP 7G: 3 1/2 in 13.30 lb/ft drill pipe, OD 88.9 mm, ID 70.2 mm"
    - "steel: G = 79.3 GPa, rho = 7850 kg/m^3 (typical)"
  sections:
    - {name: drill_pipe_3.5in, length_m: 628.3370863631616, od_m: 0.0889, id_m: 0.0702, g_pa: 7.93e+10,
       rho_kg_m3: 7850.0}
  well:
    md_m: [0.0]
    inclination_deg: [0.0]
  friction:
    mu: 0.0
    static_over_dynamic: 1.0
    sticking_speed_rad_s: 0.01
    damping_n_m_s_per_rad_m: 0.0
    mud_density_kg_m3: 0.0
  top_drive: {inertia_kg_m2: 2122.0, damping_n_m_s_per_rad: 425.0}
  bit: {contact: on_bottom, inertia_kg_m2: 367.8379993023725, damping_n_m_s_per_rad: 0.5}
  cells: {length_m: 10.0}
