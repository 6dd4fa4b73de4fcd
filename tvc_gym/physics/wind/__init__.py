"""Wind: steady wind, shear, gusts and turbulence (Dryden, von Karman) at each vehicle."""
