from fmpy import simulate_fmu
# standalone: the plant with u = 0 (the disturbance still acts)
result = simulate_fmu('lti_plant.fmu', stop_time=5.0, output_interval=1e-3,
                      output=['x[1]', 'x[2]', 'y', 'd'])
print(result['y'][-1])
