# Datasets of paper-repro: what each stands in for, how it is generated, and the checks that
# `paper-repro data verify` will run on it. Captures come from the capture simulator (issue:
# "Capture simulator, the paper's material samples, and the data stores"); until it lands, no
# dataset is generated and this list is empty. The model itself needs no data: its checks run
# against brute-force quadrature (tests/test_model.py).
schema_version: 1
datasets: []
