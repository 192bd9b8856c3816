"""The SSP that wires the closed loop of the plant and PositionController.fmu.

The controller's parameters come from :func:`harness.servo.fmu_parameters.parameters`.
:func:`system_structure` writes the SSD of ``RotaryTableLoop.ssp``: the plant
and controller FMUs, their connections and one parameter set
(``initialValues``) holding the plant parameters and the controller
parameters.
"""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

#: Component names in the SSD (interfaces: SSP users address variables as ``component.variable``).
PLANT_COMPONENT = "plant"
CONTROLLER_COMPONENT = "positionController"
#: XML namespace of OMSimulator's annotation content.
OMS_NAMESPACE = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"

#: Controller output -> plant input, and plant output -> controller input.
CONNECTIONS = (
    (CONTROLLER_COMPONENT, "motorA.torque", PLANT_COMPONENT, "motorA.torque"),
    (CONTROLLER_COMPONENT, "motorB.torque", PLANT_COMPONENT, "motorB.torque"),
    (PLANT_COMPONENT, "motorA.angle", CONTROLLER_COMPONENT, "motorA.angle"),
    (PLANT_COMPONENT, "motorB.angle", CONTROLLER_COMPONENT, "motorB.angle"),
    (PLANT_COMPONENT, "table.angle", CONTROLLER_COMPONENT, "table.angle"),
)


def _value(v) -> str:
    if isinstance(v, bool):
        return f"<ssv:Boolean value={quoteattr(str(v).lower())}/>"
    if isinstance(v, int):
        return f"<ssv:Integer value={quoteattr(str(v))}/>"
    if isinstance(v, str):
        return f"<ssv:String value={quoteattr(v)}/>"
    return f"<ssv:Real value={quoteattr(repr(float(v)))}/>"


def system_structure(plant_params: dict, controller_params: dict, stop_time: float,
                     name: str = "RotaryTableLoop") -> str:
    """SSD XML (SSP 1.0) of the closed loop with one parameter set named ``initialValues``.

    The system's ``org.openmodelica`` annotation asks OMSimulator for its fixed-step master
    (``oms-ma``) at the controller's sample time, the step the controller requires.
    """
    step = float(controller_params["controller.sampleTime"])
    def component(inst, fmu, connectors, params):
        conns = "".join(f'\n          <ssd:Connector name={quoteattr(c)} kind={quoteattr(k)}><ssc:Real/></ssd:Connector>'
                        for c, k in connectors)
        pars = "".join(f"\n                  <ssv:Parameter name={quoteattr(n)}>{_value(v)}</ssv:Parameter>"
                       for n, v in params.items())
        return f'''
      <ssd:Component name="{inst}" type="application/x-fmu-sharedlibrary" source="resources/{fmu}">
        <ssd:Connectors>{conns}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="initialValues">
                <ssv:Parameters>{pars}
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>'''

    def connectors(inst):
        return [(c[3], "input") for c in CONNECTIONS if c[2] == inst] + \
               [(c[1], "output") for c in CONNECTIONS if c[0] == inst]
    connections = "".join(
        f'\n      <ssd:Connection startElement="{a}" startConnector="{b}" endElement="{c}" endConnector="{d}"/>'
        for a, b, c, d in CONNECTIONS)
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:oms="{OMS_NAMESPACE}" version="1.0" name="{name}">
  <ssd:System name="{name}">
    <ssd:Elements>{component(PLANT_COMPONENT, "DoubleWormDrive.fmu", connectors(PLANT_COMPONENT), plant_params)}{
        component(CONTROLLER_COMPONENT, "PositionController.fmu", connectors(CONTROLLER_COMPONENT), controller_params)}
    </ssd:Elements>
    <ssd:Connections>{connections}
    </ssd:Connections>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations>
          <oms:SimulationInformation>
            <oms:FixedStepMaster description="oms-ma" stepSize={quoteattr(repr(step))}/>
          </oms:SimulationInformation>
        </oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop_time!r}"/>
</ssd:SystemStructureDescription>
'''
