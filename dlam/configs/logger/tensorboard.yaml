# TorchRL TensorboardLogger (needs `pip install tensorboard`): tensorboard --logdir ${output_dir}
backend: tensorboard
exp_name: logs
