"""``acsflow fdi ...``: the FDI commands (main.py registers them; study.py: thresholds,
table, robustness, bank; threeaxis.py: isolation, case, declared; campaign.py: campaign,
train-gru). The library they call is acsflow.fdi, which never imports them."""
