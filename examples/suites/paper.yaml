# The paper's three Khepera experiments (Figs. 12-14) as a suite.
name: paper
scenarios: [../khepera_fig12.yaml, ../khepera_fig13.yaml, ../khepera_fig14.yaml]
