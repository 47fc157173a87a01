<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="pipe_isph" guid="{6ca8b1a8-2406-1284-812c-91ad326cfcd1}" description="ISPH simulation of the emptying of a closed 2D tube after its end is opened (Benjamin's cavity, Fr = 1/2)" version="0.1.0" generationTool="pipe_isph (src/ffi/fmi2/description.rs)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="pipe_isph" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m3">
      <BaseUnit m="3"/>
    </Unit>
    <Unit name="m3/s">
      <BaseUnit m="3" s="-1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: invalid arguments, illegal call sequences, failed steps"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discarded steps (a diverging run) with the reason"/>
    <Category name="logProgress" description="Progress: initialisation, each communication step, state save and restore"/>
    <Category name="logAll" description="Everything"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="3.0" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="tube_length" valueReference="0" description="Tube length L from the closed end (x = 0) to the outlet plane (x = L); at least 2 tube_height" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="tube_height" valueReference="1" description="Tube height d (the paper's d), bottom wall to top wall" causality="parameter" variability="fixed">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="tube_width" valueReference="2" description="Width across the 2D plane: turns the flow per unit width into m3/s and m3" causality="parameter" variability="fixed">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="inclination" valueReference="3" description="Inclination from horizontal, open end lower (0 horizontal, 90 vertical)" causality="parameter" variability="fixed">
      <Real unit="deg" start="0.0" min="0.0" max="90.0"/>
    </ScalarVariable>
    <ScalarVariable name="particles_per_height" valueReference="4" description="Resolution: particles across tube_height" causality="parameter" variability="fixed">
      <Integer start="20" min="4"/>
    </ScalarVariable>
    <ScalarVariable name="density" valueReference="5" description="Liquid density" causality="parameter" variability="fixed">
      <Real unit="kg/m3" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="gravity" valueReference="6" description="Gravitational acceleration" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="scheme" valueReference="7" description="ISPH scheme: 0 = the paper as published, 1 = corrected (default)" causality="parameter" variability="fixed">
      <Integer start="1" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="shifting" valueReference="8" description="Particle shifting stabiliser (Lind et al. 2012) on" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="cfl" valueReference="9" description="Courant number of the time step, dt = cfl dx / max|u| (plus a gravity limit)" causality="parameter" variability="fixed">
      <Real start="0.2" min="0.0001" max="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="solver_tolerance" valueReference="10" description="Relative residual the pressure Poisson solve must reach" causality="parameter" variability="fixed">
      <Real start="1e-6" min="1e-12" max="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="contact_cone" valueReference="12" description="Corrected scheme: the pressure cone of the corner where the cavity meets the top wall handled exactly (on: the nose within 2% of Benjamin at the default resolution)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="threads" valueReference="11" description="Worker threads (0 = all cores); results do not depend on it" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="1024"/>
    </ScalarVariable>
    <ScalarVariable name="valve_opening" valueReference="20" description="Gate in the outlet plane, open from the bottom wall up to valve_opening * tube_height (0 closed, 1 fully open); an opening of about one particle row (tube_height / particles_per_height) may pass no liquid" causality="input" variability="continuous">
      <Real start="1.0" min="0.0" max="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="outflow_rate" valueReference="30" description="Volume flow rate through the outlet plane (core rate per unit width times tube_width)" causality="output" variability="continuous">
      <Real unit="m3/s"/>
    </ScalarVariable>
    <ScalarVariable name="front_position" valueReference="31" description="Cavity nose position, distance from the closed end (runs from tube_length toward 0)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="front_speed" valueReference="32" description="Nose speed c = -d(front_position)/dt" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="froude_number" valueReference="33" description="Drift Froude number c / sqrt(gravity tube_height)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="froude_number_depth" valueReference="34" description="The paper's depth-based Froude number, eq. (36) (eq. (40) re-derived when inclined)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cavity_depth" valueReference="35" description="Liquid depth under the cavity at a station behind the nose (0 before a cavity forms)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="liquid_volume" valueReference="36" description="Liquid volume inside the tube (core area times tube_width)" causality="output" variability="continuous">
      <Real unit="m3"/>
    </ScalarVariable>
    <ScalarVariable name="closed_end_pressure" valueReference="37" description="Mean pressure on the closed end wall" causality="output" variability="continuous">
      <Real unit="Pa"/>
    </ScalarVariable>
    <ScalarVariable name="particle_count" valueReference="38" description="Fluid particles currently simulated (falls as the tube drains)" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
