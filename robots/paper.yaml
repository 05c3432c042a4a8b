# The paper's robot: Table 1 ("Physical parameters for the dynamic model") of the arc-foot biped
# paper, read from a scan in which some entries are illegible. Two identical legs; each leg is a
# thigh hinged at the hip and a shank sliding in it (prismatic knee) that carries the arc foot.
#
# Use:  arcstudy sweep configs/paper/*.yaml configs/beyond-paper/*.yaml --robot robots/paper.yaml --out out/paper-robot
#       arcstudy robot robots/paper.yaml
# Every key is optional (a missing one takes the same default as here); see docs/config.md.
#
# No calibrate_speed: the studies then calibrate to this robot's own speed on its calibrated cycle
# (R = 0.5 m, xi_c = 16.27), which is what xi_c = 16.27 means for it.

radius: 0.5          # foot radius R [m]. Table 1 gives the range "R 0~1.0 [m]" that the studies
                     # sweep; 0.5 m is the radius of the paper's time responses (Fig. 4).
leg_length: 0.8      # hip to leg tip at impact [m]. Table 1: "l1 0.8~0.85 [m]", "l2 0.75~0.8 [m]"
                     # over a step; both legs are 0.8 m at impact, where the paths are designed.
gravity: 9.81        # [m s^-2]; not in Table 1 (standard gravity).

torso:
  mass: 15.0         # m_T [kg]: Table 1 "15[kg]", legible.
  inertia: 0.3       # I_T [kg m^2]: ILLEGIBLE in Table 1 (the entry scans as "3Bk"). Read as 0.3:
                     # a 15 kg torso about 0.5 m tall (a uniform rod: m h^2 / 12 = 0.31).
                     # Nothing was fitted to the paper's results: halving or doubling it moves
                     # Table 2's torso angles by less than 1 mrad.
  com: 0.1           # S [m]: Table 1 "S 0.1[m]", legible; taken from the hip, up the torso.

thigh:
  mass: 1.0          # m_f [kg]: Table 1 "1[kg]", legible.
  inertia: 0.01      # I_f [kg m^2]: ILLEGIBLE in Table 1 (scans as "0.0%" followed by smudge):
                     # the first two digits "0.0" are legible, the next is not; read as 0.01,
                     # a 1 kg link of about 0.35 m (m L^2 / 12 = 0.010); anything from 0.005 to
                     # 0.05 moves Table 2's torso angles by less than 0.3 mrad.
  com: 0.2           # f [m]: Table 1 "0.2[m]", legible; taken from the hip, down the leg.

shank:
  mass: 1.0          # m_s [kg] (shank + foot): Table 1 "1[kg]", legible.
  inertia: 0.05      # I_s [kg m^2]: Table 1 reads "0.05", legible (a smudge follows it).
  com: 0.4           # s [m]: Table 1 "0.4[m]", legible; taken from the leg tip, up the leg (the
                     # shank slides in the thigh, so its CoM moves with the tip).

# The motors of the electrical energy measure (cost_of_transport's `electrical`). The paper names
# none; without this section the studies use exactly these defaults for the electrical columns,
# and the gait optimiser minimises positive work. Uncomment it (or write your own) and the
# optimiser minimises the electrical energy instead. Each value is of a plausible class for a
# 20 kg biped, not a measured part of the paper's robot:
#
# actuators:
#   knee:                    # each prismatic knee: a brushless motor driving a ball screw
#     torque_constant: 0.0404  # [N m/A] maxon EC 45 flat 70 W, 24 V winding (catalogue data
#                              # sheet, part 651614, line 12)
#     resistance: 0.573        # [Ohm] the same motor, terminal resistance phase to phase (line 10)
#     lead: 0.004              # [m] a 4 mm lead ball screw (one motor revolution, 4 mm of shank
#                              # travel): the stance knee's ~180 N is then 0.11 N m at the motor,
#                              # within the motor's 0.134 N m continuous torque (line 5)
#     efficiency: 0.9          # [-] ball screws run at 90 % or more (rolling, not sliding, contact)
#   hip:                     # each hip: the same motor and a strain-wave gear
#     torque_constant: 0.0404  # [N m/A] as the knee's
#     resistance: 0.573        # [Ohm] as the knee's
#     gear_ratio: 100.0        # [-] a 100:1 harmonic drive, a common ratio for legged robots' hips
#     efficiency: 0.8          # [-] strain-wave gears: 70-85 % at rated load and speed
#   regeneration: 0.0          # [-] energy a generating motor returns to the battery: none (a
#                              # drive that dumps it in a brake resistor); 0.6-0.8 with a
#                              # regenerative drive
