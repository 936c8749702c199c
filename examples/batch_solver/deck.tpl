# ride_solver deck for condition {{ condition }} (SI units)
sprung_mass = 354.0
unsprung_mass = 40.0
tyre_stiffness = 230000.0
spring_stiffness = {{ spring_stiffness }}
damping = {{ damping }}
speed = {{ speed }}
bump_height = {{ bump_height }}
bump_length = 0.5
duration = 1.5
