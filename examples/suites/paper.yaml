# The paper's experiments as a suite: the three Khepera runs (Figs. 12-14) and the dual-arm
# run (Figs. 15-16).
name: paper
scenarios: [../khepera_fig12.yaml, ../khepera_fig13.yaml, ../khepera_fig14.yaml, ../dual_arm_fig15.yaml]
