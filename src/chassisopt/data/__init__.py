"""Data shipped with chassisopt: the public Pacejka (2006) 205/60R15 tyre property file."""
