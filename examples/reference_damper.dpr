$ Example reference damper for `chassisopt init ... --reference-from examples/reference_damper.dpr`:
$ a force-velocity table in the form a damper rig reports it, at the wheel (wheel speed, force at the
$ wheel), extension (rebound) positive. Synthetic: a digressive valve curve (blow-off near 0.13 m/s)
$ with 0.8 % scatter, so the three-parameter bilinear law fits it only approximately.
$---------------------------------------------------------------------MDI_HEADER
[MDI_HEADER]
FILE_TYPE = 'dpr'
FILE_VERSION = 4.0
FILE_FORMAT = 'ASCII'
(COMMENTS)
{comment_string}
'front strut damper, wheel-equivalent, rig speeds 26 to 1048 mm/s'
$--------------------------------------------------------------------------UNITS
[UNITS]
LENGTH = 'mm'
ANGLE = 'degrees'
FORCE = 'newton'
MASS = 'kg'
TIME = 'second'
$--------------------------------------------------------------------------CURVE
[CURVE]
{ vel force }
  -1048.0    -556.3
   -786.0    -442.6
   -524.0    -330.9
   -393.0    -270.7
   -262.0    -219.4
   -209.0    -191.3
   -157.0    -166.0
   -131.0    -146.6
   -104.0    -120.4
    -78.0     -91.5
    -52.0     -61.6
    -26.0     -30.6
      0.0       0.0
     26.0      81.4
     52.0     164.0
     78.0     245.1
    104.0     320.0
    131.0     385.2
    157.0     420.2
    209.0     483.7
    262.0     536.0
    393.0     667.5
    524.0     808.2
    786.0    1089.0
   1048.0    1353.0
