# No metric logging (the progress bar still shows the loss terms).
backend: none
exp_name: logs
