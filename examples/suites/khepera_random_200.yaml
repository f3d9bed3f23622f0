# 200 random Khepera scenarios: object start anywhere on the central table, target anywhere,
# start yaw error up to 180 deg either way, robots at random bearings around the object, and a
# random camera above the table (position, look-at jitter, field of view, fx != fy, principal
# point off-centre). Same controller settings as the paper's experiments. Draws the system
# cannot start (something outside the image, a robot on the object) are drawn again.
name: khepera_random_200
generator:
  base: ../khepera_fig12.yaml
  count: 200
  seed: 1
