from fmpy import simulate_fmu
# standalone: the controller with the measured state held at x = [1, 0], y = 0.8
result = simulate_fmu('etsmc.fmu', stop_time=1.0, output_interval=1e-3,
                      start_values={'x[1]': 1.0, 'y': 0.8, 'trigger': 3},
                      output=['u', 'shat', 'eventCount'])
print(result['eventCount'][-1])
