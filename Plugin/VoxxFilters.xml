<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="VoxxConvolution"
                 class="vtkVoxxConvolution"
                 label="Voxx Convolution">
      <Documentation
        short_help="2D/3D convolution of an image: Gaussian, box, Laplacian, sharpen, Sobel, median or a custom kernel."
        long_help="Filters one point array of an image, every channel on its own, with a Gaussian (sigma in world units), box mean, Laplacian, unsharp-mask sharpen, Sobel gradient magnitude, median or custom kernel, in 3D or slice by slice, with a choice of what lies outside the image.">
        Filters the selected point array of an image (every component on its own). Gaussian:
        sigma per axis in world units (e.g. micrometres), cut at RadiusFactor sigmas. Box and
        Median: KernelSize voxels. Laplacian and Sobel: derivatives in world units (output float
        by default). Sharpen: input + SharpenAmount (input - Gaussian). Custom: KernelSize
        coefficients, x fastest, applied as a true convolution. Kernels that factor into 1D
        kernels run separably. Pieces and threads give the same result as a single run.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData" />
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" />
        <Documentation>The image to filter.</Documentation>
      </InputProperty>
      <InputProperty name="KernelImage" port_index="1" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData" />
        </DataTypeDomain>
        <Documentation>
          Optional, for Custom: an image whose first component is the kernel (its dimensions
          are the kernel size, odd). Takes precedence over KernelCoefficients.
        </Documentation>
        <Hints>
          <Optional />
        </Hints>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Input Array"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input" />
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array to filter. Default: the active scalars.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="KernelType" command="SetKernelType" number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Gaussian" />
          <Entry value="1" text="Box" />
          <Entry value="2" text="Laplacian" />
          <Entry value="3" text="Sharpen" />
          <Entry value="4" text="Sobel" />
          <Entry value="5" text="Median" />
          <Entry value="6" text="Custom" />
        </EnumerationDomain>
        <Documentation>The kernel. Default: Gaussian.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Dimensionality" command="SetDimensionality" number_of_elements="1"
                         default_values="3">
        <EnumerationDomain name="enum">
          <Entry value="2" text="2D (each slice)" />
          <Entry value="3" text="3D" />
        </EnumerationDomain>
        <Documentation>3D, or each z slice on its own. Default: 3D.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="StandardDeviation" command="SetStandardDeviation"
                            number_of_elements="3" default_values="1 1 1">
        <DoubleRangeDomain name="range" min="0 0 0" />
        <Documentation>
          Gaussian and Sharpen: standard deviation along x, y, z in world units (the image's
          spacing units); each must be > 0. Default: 1 1 1.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="KernelType" values="0 3" />
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="RadiusFactor" command="SetRadiusFactor" number_of_elements="1"
                            default_values="3">
        <DoubleRangeDomain name="range" min="0.5" max="6" />
        <Documentation>
          Gaussian and Sharpen: the kernel reaches this many standard deviations. Default: 3.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="KernelType" values="0 3" />
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SharpenAmount" command="SetSharpenAmount" number_of_elements="1"
                            default_values="1">
        <DoubleRangeDomain name="range" min="0" max="10" />
        <Documentation>Sharpen: weight of the detail added back. Default: 1.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="KernelType" value="3" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="KernelSize" command="SetKernelSize" number_of_elements="3"
                         default_values="3 3 3">
        <IntRangeDomain name="range" min="1 1 1" max="31 31 31" />
        <Documentation>
          Box, Median and Custom: kernel size in voxels along x, y, z; odd. Default: 3 3 3.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="KernelType" values="1 5 6" />
        </Hints>
      </IntVectorProperty>
      <DoubleVectorProperty name="KernelCoefficients" command="AddKernelCoefficient"
                            clean_command="RemoveAllKernelCoefficients" repeat_command="1"
                            number_of_elements_per_command="1" use_index="0"
                            number_of_elements="0">
        <Documentation>
          Custom: the KernelSize product of coefficients, x fastest (then y, then z).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="KernelType" value="6" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="BoundaryMode" command="SetBoundaryMode" number_of_elements="1"
                         default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Zero" />
          <Entry value="1" text="Clamp" />
          <Entry value="2" text="Mirror" />
          <Entry value="3" text="Wrap" />
        </EnumerationDomain>
        <Documentation>
          What lies outside the image: Zero; Clamp (the edge voxel); Mirror (reflection about
          the edge voxel, not repeated); Wrap (periodic). Default: Clamp.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="OutputScalarType" command="SetOutputScalarType"
                         number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="Input type" />
          <Entry value="2" text="Float" />
        </EnumerationDomain>
        <Documentation>
          Auto: the input type, but float for Laplacian and Sobel. Input type: always the input
          type (rounded, clamped). Float: 32-bit float. Default: Auto.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads"
                         number_of_elements="1" default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256" />
        <Documentation>Threads; 0 uses every core. Default: 0.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Backend" command="SetBackend" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="CPU" />
          <Entry value="2" text="CUDA" />
        </EnumerationDomain>
        <Documentation>
          Where the filter runs. Auto: on the GPU (CUDA) when this build has the CUDA backend and
          a device is present, else on the CPU. CUDA: on the GPU, falling back to the CPU with a
          warning when it cannot (the median, 32/64-bit and int8 arrays always run on the CPU).
          The GPU repeats the CPU's arithmetic in order, so its output is the CPU's to the bit
          (tested on an NVIDIA H100). Default: Auto.
        </Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="Voxx" />
      </Hints>
    </SourceProxy>
    <SourceProxy name="VoxxCMapSegmenter"
                 class="vtkVoxxCMapSegmenter"
                 label="Voxx Topological Map Segmenter">
      <Documentation
        short_help="3D segmentation on the minimal combinatorial map: region image, region table (volume, intensity, Euler characteristic, Betti numbers, inclusion tree) and the map's faces."
        long_help="Builds the minimal 3D combinatorial (topological) map of a label image, or of a grey image segmented by region merging, and reports every region's size, intensity, neighbours and topology.">
        Label equality: regions are the 6-connected sets of voxels of one label (integer
        labels; floating-point arrays only when every value is an integer). Intensity
        difference: voxels in one value bin of width Threshold start a region; adjacent regions
        merge while their means differ by at most Threshold; regions smaller than
        MinimumRegionSize merge into the most similar neighbour. Outputs: the image with
        RegionId, the region table (RegionId, Label, VoxelCount, Volume, bounds, centroid,
        intensity statistics, SurfaceArea, BoundaryFaceCount, AdjacentRegions, TouchesBorder,
        ParentRegionId, EulerCharacteristic, Betti0-2) and the map's faces (one quad per
        boundary surfel with RegionIdA/RegionIdB and FaceId), edges and vertices. Topology by the
        (6,26) convention: chi = voxels - face pairs + 2x2 squares - 2x2x2 blocks; Betti2 =
        enclosed cavities; Betti1 = Betti0 + Betti2 - chi.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData" />
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" />
        <Documentation>The label image or grey image.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Input Array"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input" />
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The labels (or grey values) to segment, first component. Default: the active scalars.</Documentation>
      </StringVectorProperty>
      <StringVectorProperty name="SelectIntensityArray" label="Intensity Array"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" default_values="1" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input" />
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The array whose first component gives the table's intensity statistics.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="MergeCriterion" command="SetMergeCriterion" number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Label equality" />
          <Entry value="1" text="Intensity difference" />
        </EnumerationDomain>
        <Documentation>Label equality for label images; intensity difference for grey images. Default: Label equality.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Threshold" command="SetThreshold" number_of_elements="1"
                            default_values="1">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>Intensity difference: bin width and largest mean difference that merges (value units, &gt; 0). Default: 1.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="MergeCriterion" value="1" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="MinimumRegionSize" command="SetMinimumRegionSize"
                         number_of_elements="1" default_values="1">
        <IntRangeDomain name="range" min="1" />
        <Documentation>Intensity difference: smaller regions merge into their most similar neighbour. Default: 1 (none).</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="MergeCriterion" value="1" />
        </Hints>
      </IntVectorProperty>
      <IntVectorProperty name="SplitTouching" command="SetSplitTouching"
                         number_of_elements="1" default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>Intensity difference: split regions that are not near-perfect ellipsoids (filling less than 98 % of their moment ellipsoid: objects in contact, merged; objects cut by the image border included, backgrounds not) at the necks of their distance transform (one piece per maximum of the distance whose dynamic is at least 5 % of its depth and one voxel), then, where objects overlap too deeply for a neck, between two fitted ellipsoids when they explain the shape much better than one; each piece keeps at least max(Minimum Region Size, 64) voxels. Default: off.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="MergeCriterion" value="1" />
        </Hints>
      </IntVectorProperty>
      <IntVectorProperty name="PreserveTopology" command="SetPreserveTopology"
                         number_of_elements="1" default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>Intensity difference: make no merge whose union would not have the Betti numbers of both regions (no cavity filled, no tunnel closed or opened; each candidate checked exactly). Regions that no merge can absorb without a change stay, even below Minimum Region Size. Default: off.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="MergeCriterion" value="1" />
        </Hints>
      </IntVectorProperty>
      <IntVectorProperty name="GenerateMapGeometry" command="SetGenerateMapGeometry"
                         number_of_elements="1" default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>Make the third output (the map's faces, edges, vertices). Default: on.</Documentation>
      </IntVectorProperty>
      <IdTypeVectorProperty name="MaximumDarts" command="SetMaximumDarts" number_of_elements="1"
                            default_values="33554432" panel_visibility="advanced">
        <Documentation>Largest map built, in darts (building peaks near 130 bytes a dart); a larger one is refused with an error. Default: 2^25.</Documentation>
      </IdTypeVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads"
                         number_of_elements="1" default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256" />
        <Documentation>Threads of the matrix pass; 0 uses every core. Default: 0.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Backend" command="SetBackend" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="CPU" />
          <Entry value="2" text="CUDA" />
        </EnumerationDomain>
        <Documentation>
          Where the intervoxel matrix of the final partition is computed. Auto: on the GPU (CUDA)
          when this build has the CUDA backend and a device is present, else on the CPU. CUDA: on
          the GPU, falling back to the CPU with a warning when it cannot. The GPU's matrix is the
          CPU's bit for bit (tested on an NVIDIA H100); the map is built from it on the CPU.
          Default: Auto.
        </Documentation>
      </IntVectorProperty>
      <OutputPort name="Regions" index="0" />
      <OutputPort name="Region Table" index="1" />
      <OutputPort name="Topological Map" index="2" />
      <Hints>
        <ShowInMenu category="Voxx" />
        <!-- The map's faces include the image's border, a closed box around everything: shown
             only when its eye is clicked. -->
        <View type="None" port="2" />
      </Hints>
    </SourceProxy>

    <SourceProxy name="VoxxRegionSelector"
                 class="vtkVoxxRegionSelector"
                 label="Voxx Region Selector">
      <Documentation
        short_help="Keeps chosen regions of a region image (by id or seed point), as a mask or a cropped sub-volume."
        long_help="Keeps the regions chosen by id or by a seed point; outputs a Mask array and every point array zeroed outside them, over the whole image or cropped to their bounding box.">
        Chooses regions of a RegionId image (from Voxx Topological Map Segmenter) by id, or the
        region under a seed point (world coordinates). Output: Mask (1 inside) and every other
        point array set to 0 outside the chosen regions, over the whole extent (Mask) or cropped
        to the regions' bounding box plus Margin voxels (Crop).
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData" />
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" />
        <Documentation>An image with a region-id point array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectRegionIdArray" label="Region Id Array"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" default_values="0;0;0;0;RegionId" default_values_delimiter=";" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input" />
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The integer region-id array. Default: RegionId.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="SelectionMode" command="SetSelectionMode" number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Region ids" />
          <Entry value="1" text="Seed point" />
        </EnumerationDomain>
        <Documentation>Choose by ids, or the region under SeedPoint. Default: Region ids.</Documentation>
      </IntVectorProperty>
      <IdTypeVectorProperty name="RegionIds" command="AddRegionId" clean_command="RemoveAllRegionIds"
                            repeat_command="1" number_of_elements_per_command="1"
                            use_index="0" number_of_elements="0">
        <Documentation>The region ids to keep.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="SelectionMode" value="0" />
        </Hints>
      </IdTypeVectorProperty>
      <DoubleVectorProperty name="SeedPoint" command="SetSeedPoint" number_of_elements="3"
                            default_values="0 0 0">
        <BoundsDomain name="range" default_mode="mid" mode="normal">
          <RequiredProperties>
            <Property function="Input" name="Input" />
          </RequiredProperties>
        </BoundsDomain>
        <Documentation>
          World point whose region is kept (Seed point mode). In the GUI a handle in the render
          view: drag it onto a region, or press P with the mouse over a surface to put it there.
          Default: the centre of the input's bounds.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="SelectionMode" value="1" />
        </Hints>
      </DoubleVectorProperty>
      <PropertyGroup label="Seed Point" panel_widget="InteractiveHandle">
        <Property function="WorldPosition" name="SeedPoint" />
        <Property function="Input" name="Input" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="SelectionMode" value="1" />
        </Hints>
      </PropertyGroup>
      <IntVectorProperty name="OutputMode" command="SetOutputMode" number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Mask" />
          <Entry value="1" text="Crop" />
        </EnumerationDomain>
        <Documentation>Mask: the whole extent. Crop: the chosen regions' bounding box plus Margin. Default: Mask.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Margin" command="SetMargin" number_of_elements="1"
                         default_values="0">
        <IntRangeDomain name="range" min="0" />
        <Documentation>Crop: voxels added on every side of the box. Default: 0.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="Voxx" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
